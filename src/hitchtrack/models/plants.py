"""The plants the compiled loop runs, by name: one :class:`PlantKernel` per plant module.

A plant module (:mod:`hitchtrack.models.dynamic`, :mod:`hitchtrack.models.kinematic`) gives
the loop of :mod:`hitchtrack.simulation.step` its state layout and four jitable kernels:

* ``plant_row(plant) -> (row, table)``: the parameter row (speed [m/s] first) and a
  table (a 1-D array, e.g. the soil's draft profile);
* ``plant_initial(rear_x, rear_y, heading, steering, row, x)``: the state at a pose of O;
* ``plant_outputs(x, row)``: pose of O (x [m], y [m], ψ [rad]), wheel angle δ [rad], yaw rate
  [rad/s] and the true sideslip angles β_R, β_F [rad];
* ``plant_derivative(t, x, u, row, table, out)``: dx/dt under the command ``u`` [rad];
* ``plant_actuator(row)``: the dead time [s] the loop delays commands by and the steering
  sensor's offset [rad];
* optionally ``plant_derivative_lanes(t, x, lane, u, rows, out)``: the derivative of
  column ``lane`` of states, rows and ``out`` laid out across runs (state × lanes), with the
  arithmetic of ``plant_derivative`` to the bit for the rows ``plant_lanes_ready(row)``
  accepts; the batch engine then integrates those runs of a block together in a loop that
  vectorises (:func:`hitchtrack.simulation.step.lanes_rk4`), the others one by one.

A robot carrying a side-shift frame is a plant too (:func:`framed_kernel`, named
``"<robot>+side-shift"``): the robot's state and row, then the frame's
(:mod:`hitchtrack.models.side_shift`); its two more kernels, ``plant_frame(x, row)`` (q [m],
stroke [m], the frame sensor's and the antenna's noise [m]) and ``plant_hold_shift(x, q_c)``
(the shift command held over the tick), are :func:`no_frame` and :func:`no_hold` for a robot
without frame, so its runs are those of the loop without frame, to the bit.

A new plant (a skid-steer robot, a trailed implement) is one such module plus one entry in
:data:`PLANTS`; the loop is compiled for it (:func:`hitchtrack.simulation.step.plant_loop`).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from hitchtrack._compiled import jitable, specialised
from hitchtrack.models import dynamic, kinematic, side_shift

__all__ = ["FRAMED_SUFFIX", "PLANTS", "PlantKernel", "framed_kernel", "no_frame", "no_hold",
           "plant_kernel"]

#: Suffix of the name of a robot plant carrying a side-shift frame.
FRAMED_SUFFIX = "+side-shift"


def no_frame(x: np.ndarray, row: np.ndarray) -> tuple[float, float, float, float]:
    """A robot without frame: q = 0, no stroke, no frame sensor, no antenna (NaN)."""
    return 0.0, 0.0, 0.0, math.nan


def no_hold(x: np.ndarray, command: float) -> None:
    """A robot without frame ignores the shift command."""


for _kernel_function in (no_frame, no_hold):
    jitable(_kernel_function)


@dataclass(frozen=True)
class PlantKernel:
    """The compiled loop's view of one plant model.

    Attributes
    ----------
    name : str
        The scenario's ``plant`` name.
    plant_type : type
        The plant class :meth:`~hitchtrack.simulation.Scenario.build_plant` returns.
    state_size : int
        Length of the state vector.
    row_fields : tuple of str
        Names of the parameter row's entries (``"speed"`` first).
    row : callable
        ``row(plant) -> (row, table)``.
    initial, outputs, derivative, actuator : callable
        The jitable kernels (module docstring).
    frame, hold_shift : callable
        ``plant_frame`` and ``plant_hold_shift`` (module docstring).
    framed : bool
        Whether the plant carries a side-shift frame.
    lanes_derivative, lanes_ready : callable or None
        ``plant_derivative_lanes`` and ``plant_lanes_ready`` (module docstring), or ``None``.
    """

    name: str
    plant_type: type
    state_size: int
    row_fields: tuple[str, ...]
    row: Callable[[Any], tuple[np.ndarray, np.ndarray]]
    initial: Callable[..., None]
    outputs: Callable[..., tuple[float, ...]]
    derivative: Callable[..., None]
    actuator: Callable[[np.ndarray], tuple[float, float]]
    frame: Callable[..., tuple[float, float, float, float]] = no_frame
    hold_shift: Callable[..., None] = no_hold
    framed: bool = False
    lanes_derivative: Callable[..., None] | None = None
    lanes_ready: Callable[[np.ndarray], bool] | None = None

    def __post_init__(self) -> None:
        if self.row_fields[:1] != ("speed",):
            raise ValueError(f"plant {self.name!r}: its row must start with 'speed'")

    @property
    def bindings(self) -> dict[str, Any]:
        """The kernels under the names the loop calls them by."""
        return {"plant_initial": self.initial, "plant_outputs": self.outputs,
                "plant_derivative": self.derivative, "plant_actuator": self.actuator,
                "plant_frame": self.frame, "plant_hold_shift": self.hold_shift}


def _kernel_of(name: str, module: Any, plant_type: type) -> PlantKernel:
    return PlantKernel(name, plant_type, module.STATE_SIZE, module.ROW_FIELDS, module.plant_row,
                       module.plant_initial, module.plant_outputs, module.plant_derivative,
                       module.plant_actuator,
                       lanes_derivative=getattr(module, "plant_derivative_lanes", None),
                       lanes_ready=getattr(module, "plant_lanes_ready", None))


def framed_kernel(robot: PlantKernel, shifted_derivative: Callable[..., None]) -> PlantKernel:
    """The plant ``robot`` carrying a side-shift frame (module docstring).

    ``shifted_derivative(t, x, u, q_c, row, table, shift_row, out)`` is the robot's derivative
    with the frame (:func:`~hitchtrack.models.side_shift.shifted_plant_derivative` or its
    kinematic twin); the frame's kernels of :mod:`hitchtrack.models.side_shift` are
    specialised to it. The row is the robot's; the loop appends the frame's
    (:func:`~hitchtrack.models.side_shift.side_shift_row`).
    """
    kernels = specialised({"frame_initial": side_shift.frame_initial,
                           "frame_derivative": side_shift.frame_derivative},
                          robot_initial=robot.initial,
                          robot_shifted_derivative=shifted_derivative)
    return PlantKernel(robot.name + FRAMED_SUFFIX, robot.plant_type,
                       robot.state_size + side_shift.FRAME_STATE_SIZE,
                       robot.row_fields + side_shift.SHIFT_ROW_FIELDS, robot.row,
                       kernels["frame_initial"], robot.outputs, kernels["frame_derivative"],
                       robot.actuator, side_shift.frame_state, side_shift.frame_hold, True)


_DYNAMIC = _kernel_of("dynamic", dynamic, dynamic.DynamicBicycle)
_KINEMATIC = _kernel_of("kinematic", kinematic, kinematic.KinematicBicycle)
#: name → plant kernel. Names are those of :attr:`hitchtrack.simulation.Scenario.plant`, and
#: each with :data:`FRAMED_SUFFIX` for the robot carrying a side-shift frame.
PLANTS: dict[str, PlantKernel] = {
    "dynamic": _DYNAMIC,
    "kinematic": _KINEMATIC,
    "dynamic" + FRAMED_SUFFIX: framed_kernel(_DYNAMIC, side_shift.shifted_plant_derivative),
    "kinematic" + FRAMED_SUFFIX: framed_kernel(_KINEMATIC,
                                               side_shift.kinematic_shifted_derivative),
}


def plant_kernel(plant: object, framed: bool = False) -> PlantKernel:
    """The :class:`PlantKernel` of a plant object (by its type), with a frame when ``framed``.

    Raises
    ------
    ValueError
        For a plant type no entry of :data:`PLANTS` has.
    """
    for entry in PLANTS.values():
        if type(plant) is entry.plant_type and entry.framed == framed:
            return entry
    raise ValueError(f"no plant kernel for {type(plant).__name__}; known: "
                     f"{[entry.plant_type.__name__ for entry in PLANTS.values()]}")
