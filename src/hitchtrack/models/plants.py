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
  sensor's offset [rad].

A new plant (a skid-steer robot, a trailed implement) is one such module plus one entry in
:data:`PLANTS`; the loop is compiled for it (:func:`hitchtrack.simulation.step.plant_loop`).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from hitchtrack.models import dynamic, kinematic

__all__ = ["PLANTS", "PlantKernel", "plant_kernel"]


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

    def __post_init__(self) -> None:
        if self.row_fields[:1] != ("speed",):
            raise ValueError(f"plant {self.name!r}: its row must start with 'speed'")

    @property
    def bindings(self) -> dict[str, Any]:
        """The kernels under the names the loop calls them by."""
        return {"plant_initial": self.initial, "plant_outputs": self.outputs,
                "plant_derivative": self.derivative, "plant_actuator": self.actuator}


def _kernel_of(name: str, module: Any, plant_type: type) -> PlantKernel:
    return PlantKernel(name, plant_type, module.STATE_SIZE, module.ROW_FIELDS, module.plant_row,
                       module.plant_initial, module.plant_outputs, module.plant_derivative,
                       module.plant_actuator)


#: name → plant kernel. Names are those of :attr:`hitchtrack.simulation.Scenario.plant`.
PLANTS: dict[str, PlantKernel] = {
    "dynamic": _kernel_of("dynamic", dynamic, dynamic.DynamicBicycle),
    "kinematic": _kernel_of("kinematic", kinematic, kinematic.KinematicBicycle),
}


def plant_kernel(plant: object) -> PlantKernel:
    """The :class:`PlantKernel` of a plant object (by its type).

    Raises
    ------
    ValueError
        For a plant type no entry of :data:`PLANTS` has.
    """
    for entry in PLANTS.values():
        if type(plant) is entry.plant_type:
            return entry
    raise ValueError(f"no plant kernel for {type(plant).__name__}; known: "
                     f"{[entry.plant_type.__name__ for entry in PLANTS.values()]}")
